/* The String variables (fmu_shell.h): texts the instance owns beside its state block, each
 * copied when set; an FMU state holds them after the block, one after another, each ending in its
 * NUL, in value-reference order (a model without Strings has a state of the block alone). */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include "fmu_shell.h"

#include <stdlib.h>
#include <string.h>

static char* copy_text(const char* text)
{
    const size_t size = strlen(text) + 1;
    char* copy = malloc(size);
    if (copy) memcpy(copy, text, size);
    return copy;
}

void tp_free_texts(char** texts, int n)
{
    if (!texts) return;
    for (int k = 0; k < n; ++k) free(texts[k]);
    free(texts);
}

/* A texts array: each String variable's text from `packed` (the texts one after another, each
 * ending in its NUL, as an FMU state holds them) or, packed NULL, its start; NULL if out of memory. */
char** tp_new_texts(const tp_model* model, const char* packed)
{
    char** texts = calloc((size_t)model->n_variables, sizeof *texts);
    if (!texts) return NULL;
    for (int k = 0; k < model->n_variables; ++k) {
        if (model->variables[k].type != TP_STRING) continue;
        const char* text = packed ? packed : model->variables[k].text ? model->variables[k].text : "";
        if (!(texts[k] = copy_text(text))) {
            tp_free_texts(texts, model->n_variables);
            return NULL;
        }
        if (packed) packed += strlen(packed) + 1;
    }
    return texts;
}

void tp_use_texts(tp_instance* inst, char** texts)
{
    tp_free_texts(inst->texts, inst->model->n_variables);
    inst->texts = texts;
    inst->texts_version += 1;
}

char** tp_copy_texts(const char* const* values, size_t n)
{
    char** copies = calloc(n ? n : 1, sizeof *copies);
    for (size_t k = 0; copies && k < n; ++k) {
        if ((copies[k] = copy_text(values[k]))) continue;
        while (k > 0) free(copies[--k]);
        free(copies);
        copies = NULL;
    }
    return copies;
}

void tp_replace_texts(tp_instance* inst, const unsigned int* vr, size_t n, char** copies)
{
    for (size_t k = 0; k < n; ++k) {
        free(inst->texts[vr[k]]);
        inst->texts[vr[k]] = copies[k];
    }
    free(copies);
    inst->texts_version += 1;
}

/* the bytes an FMU state holds after the core block: each String's text and its NUL */
size_t tp_texts_size(const tp_instance* inst)
{
    size_t size = 0;
    for (int k = 0; k < inst->model->n_variables; ++k)
        if (inst->texts[k]) size += strlen(inst->texts[k]) + 1;
    return size;
}

/* the size of an FMU state this build made (tp_get_state, tp_deserialize): the block and its texts */
size_t tp_state_size(const tp_instance* inst, const void* state)
{
    size_t size = inst->core_size;
    for (int k = 0; k < inst->model->n_variables; ++k)
        if (inst->model->variables[k].type == TP_STRING) size += strlen((const char*)state + size) + 1;
    return size;
}

/* the bytes of the texts packed in `bytes`, or (size_t)-1 if they do not end within `available` */
size_t tp_packed_size(const tp_model* model, const char* bytes, size_t available)
{
    size_t used = 0;
    for (int k = 0; k < model->n_variables; ++k) {
        if (model->variables[k].type != TP_STRING) continue;
        const char* end = memchr(bytes + used, '\0', available - used);
        if (!end) return (size_t)-1;
        used = (size_t)(end - bytes) + 1;
    }
    return used;
}

void tp_pack_texts(const tp_instance* inst, char* packed)
{
    for (int k = 0; k < inst->model->n_variables; ++k) {
        if (!inst->texts[k]) continue;
        const size_t size = strlen(inst->texts[k]) + 1;
        memcpy(packed, inst->texts[k], size);
        packed += size;
    }
}
