# expect: expected a mapping of scenario keys
- just
- a list
