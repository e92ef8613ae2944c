# Fails when docs/config_reference.md differs from what `surfrec config --reference` prints, so the
# committed configuration reference cannot drift from the parameter metadata in the code.
# cmake -DSURFREC=<surfrec binary> -DREFERENCE=<docs/config_reference.md> -DOUTPUT=<scratch file> -P config_reference_test.cmake
execute_process(COMMAND ${SURFREC} config --reference
                OUTPUT_VARIABLE generated ERROR_VARIABLE errors RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "surfrec config --reference failed (${rc}): ${errors}")
endif()
file(READ ${REFERENCE} committed)
if(NOT generated STREQUAL committed)
  file(WRITE ${OUTPUT} "${generated}")
  message(FATAL_ERROR "${REFERENCE} is out of date; the generated reference is in ${OUTPUT}. "
                      "Regenerate it with: surfrec config --reference > docs/config_reference.md")
endif()
message(STATUS "${REFERENCE} matches surfrec config --reference")
