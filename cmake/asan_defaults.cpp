// Compiled into every target of a sanitized build (DEFLECT_SANITIZE) only. Open MPI's MPI_Init keeps
// allocations for the life of the process, which LeakSanitizer reports at exit as leaks; they are not
// ours. Off by default here, so that a child process started with a cleared environment (the run
// tests' `env -i deflect solve ...`) does not fail on them; ASAN_OPTIONS still overrides it.
extern "C" [[gnu::used]] const char* __asan_default_options();
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }
