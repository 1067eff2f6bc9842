# coab_warnings: the warning set every project target builds with (-Wall -Wextra -Wshadow, clean).
add_library(coab_warnings INTERFACE)
target_compile_options(coab_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic>)
if(COAB_WERROR)
  target_compile_options(coab_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
endif()
