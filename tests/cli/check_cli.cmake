# Runs EXE with ARGS (a ;-list), checks the exit status and that stdout+stderr contain EXPECT_TEXT.
# With ABSENT (a path): the file is removed first and must not exist afterwards, nor any
# temporary file next to it (a failed run leaves no output, not even half of one).
if(DEFINED ABSENT)
  file(REMOVE ${ABSENT})
endif()
execute_process(COMMAND ${EXE} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                WORKING_DIRECTORY ${WORKDIR} TIMEOUT 300)
set(all "${out}${err}")
if(NOT rc STREQUAL "${EXPECT_EXIT}")
  message(FATAL_ERROR "exit status ${rc}, expected ${EXPECT_EXIT}\n--- output ---\n${all}")
endif()
string(FIND "${all}" "${EXPECT_TEXT}" pos)
if(pos EQUAL -1)
  message(FATAL_ERROR "output lacks '${EXPECT_TEXT}'\n--- output ---\n${all}")
endif()
if(DEFINED ABSENT)
  file(GLOB leftovers "${ABSENT}" "${ABSENT}.tmp-*")
  if(leftovers)
    message(FATAL_ERROR "the failed run left ${leftovers} behind")
  endif()
endif()
message(STATUS "ok: exit ${rc}, found '${EXPECT_TEXT}'")
