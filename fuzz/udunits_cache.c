/* fuzz/udunits_cache.c: keeps one UDUNITS-2 unit database for the whole fuzzing process.
 *
 * The library loads the XML database for every scenario or quantity it parses (about 4 ms
 * without sanitizers, 18 ms under ASan) and frees it afterwards; that would cap a harness at a
 * few dozen executions per second. When MFT_FUZZ_UDUNITS_CACHE=1 (fuzz/run.sh sets it for the
 * timed runs), this file interposes ut_read_xml and ut_free_system: the first load is kept and
 * handed out again, and freeing it is a no-op; every other call goes to the real library
 * (dlsym RTLD_NEXT). Units parsed from the database are still created and freed by the library
 * exactly as without the cache, so LeakSanitizer and ASan still check all of our unit handling;
 * what the cache hides is only a use of the database after mft has freed it (which the corpus
 * run without the cache, SECONDS = 0, would catch). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>

#include <udunits2.h>

typedef ut_system *read_xml_fn(const char *);
typedef void free_system_fn(ut_system *);

static ut_system *cached_system;
static int cache_mode = -1; /* -1: not decided yet */

static int cache_enabled(void) {
    if (cache_mode < 0) {
        const char *v = getenv("MFT_FUZZ_UDUNITS_CACHE");
        cache_mode = v != NULL && strcmp(v, "1") == 0;
    }
    return cache_mode;
}

static read_xml_fn *real_read_xml(void) {
    static read_xml_fn *fn;
    if (fn == NULL) {
        void *sym = dlsym(RTLD_NEXT, "ut_read_xml");
        if (sym == NULL) abort();
        memcpy(&fn, &sym, sizeof fn); /* object to function pointer, without a cast warning */
    }
    return fn;
}

static free_system_fn *real_free_system(void) {
    static free_system_fn *fn;
    if (fn == NULL) {
        void *sym = dlsym(RTLD_NEXT, "ut_free_system");
        if (sym == NULL) abort();
        memcpy(&fn, &sym, sizeof fn);
    }
    return fn;
}

ut_system *ut_read_xml(const char *path) {
    if (!cache_enabled() || path != NULL) return real_read_xml()(path);
    if (cached_system == NULL) cached_system = real_read_xml()(NULL);
    return cached_system;
}

void ut_free_system(ut_system *system) {
    if (system != NULL && system == cached_system) return;
    real_free_system()(system);
}
