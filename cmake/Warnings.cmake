# coab_warnings: the warning set every project target builds with (-Wall -Wextra -Wshadow, clean).
add_library(coab_warnings INTERFACE)
target_compile_options(coab_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic>)
# GCC 12 reports -Wrestrict inside libstdc++'s std::string concatenation at -O2 and above, on
# correct code (GCC bug 105329, fixed in GCC 13); silence only that, only there.
target_compile_options(coab_warnings INTERFACE
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
if(COAB_WERROR)
  target_compile_options(coab_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
endif()
