// tinyobjloader compiled into the fuzz binary (scripts/fuzz.sh), so that libFuzzer sees coverage and
// the sanitizers see memory inside the OBJ parser too; the product links the system library, built
// the same way (single precision, the default).
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
