/* The instances a binary made: a pointer a host passes is used only if it is in this list (the bridge's, the FMI 3.0
 * loader's), so that a second free or another FMU's pointer is never dereferenced. Emptied, it frees its memory: a
 * library with no instance left holds nothing and may be unloaded. */
#ifndef PHRI_FMU_REGISTRY_H
#define PHRI_FMU_REGISTRY_H

#include <pthread.h>
#include <stdlib.h>

typedef struct {
    pthread_mutex_t lock;
    void **items;
    size_t n, capacity;
} Registry;

#define REGISTRY_INIT {PTHREAD_MUTEX_INITIALIZER, NULL, 0, 0}

/* `pointer` if it is in the registry, else NULL. */
static inline void *registry_find(Registry *registry, const void *pointer) {
    void *found = NULL;
    if (pointer == NULL) return NULL;
    pthread_mutex_lock(&registry->lock);
    for (size_t i = 0; i < registry->n && found == NULL; i++)
        if (registry->items[i] == pointer) found = registry->items[i];
    pthread_mutex_unlock(&registry->lock);
    return found;
}

/* 1, or 0 when out of memory. */
static inline int registry_add(Registry *registry, void *pointer) {
    int ok = 1;
    pthread_mutex_lock(&registry->lock);
    if (registry->n == registry->capacity) {
        size_t capacity = registry->capacity ? 2 * registry->capacity : 16;
        void **grown = realloc(registry->items, capacity * sizeof *grown);
        if (grown == NULL) ok = 0;
        else registry->items = grown, registry->capacity = capacity;
    }
    if (ok) registry->items[registry->n++] = pointer;
    pthread_mutex_unlock(&registry->lock);
    return ok;
}

/* Take `pointer` out; 0 when it was not in (freed already, or never one of these). */
static inline int registry_remove(Registry *registry, const void *pointer) {
    int found = 0;
    pthread_mutex_lock(&registry->lock);
    for (size_t i = 0; i < registry->n && !found; i++)
        if (registry->items[i] == pointer) {
            registry->items[i] = registry->items[--registry->n];
            found = 1;
        }
    if (registry->n == 0) {
        free(registry->items);
        registry->items = NULL;
        registry->capacity = 0;
    }
    pthread_mutex_unlock(&registry->lock);
    return found;
}

static inline size_t registry_count(Registry *registry) {
    size_t n;
    pthread_mutex_lock(&registry->lock);
    n = registry->n;
    pthread_mutex_unlock(&registry->lock);
    return n;
}

#endif
