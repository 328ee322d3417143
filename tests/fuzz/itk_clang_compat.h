// Forced into the ITK translation units of the fuzz build (CMakeLists.txt, TVCAST_FUZZ): Debian 12's
// ITK 5.2 generated its compiler detection for GCC only and stops on clang ("Unsupported
// compiler"). It is read here once as if from GCC 12, whose features clang 14 has too; its
// include guard keeps ITK's own include from reading it again.
#pragma push_macro("__clang__")
#pragma push_macro("__GNUC__")
#pragma push_macro("__GNUC_MINOR__")
#pragma push_macro("__GNUC_PATCHLEVEL__")
#undef __clang__
#undef __GNUC__
#undef __GNUC_MINOR__
#undef __GNUC_PATCHLEVEL__
#define __GNUC__ 12
#define __GNUC_MINOR__ 2
#define __GNUC_PATCHLEVEL__ 0
#include <itk_compiler_detection.h>
#pragma pop_macro("__GNUC_PATCHLEVEL__")
#pragma pop_macro("__GNUC_MINOR__")
#pragma pop_macro("__GNUC__")
#pragma pop_macro("__clang__")
