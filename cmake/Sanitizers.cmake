# COAB_SANITIZE=ON builds everything with AddressSanitizer + UndefinedBehaviorSanitizer.
# UBSan findings abort (no recovery) so that a test run fails on the first one.
if(COAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
