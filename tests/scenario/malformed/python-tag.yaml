# expect: YAML syntax error
!!python/object/apply:os.system ["touch /tmp/cosim-pwned"]
