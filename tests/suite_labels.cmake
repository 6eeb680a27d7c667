# Writes OUTPUT: a ctest include file that labels every doctest case of each suite in
# SUITES (comma-separated) with the suite's name. One run of TEST_EXECUTABLE per suite, where
# doctest_discover_tests(... ADD_LABELS 1) runs it once per case (seconds per link in a
# sanitized build).
set(script "")
string(REPLACE "," ";" SUITES "${SUITES}")
foreach(suite ${SUITES})
  execute_process(COMMAND "${TEST_EXECUTABLE}" --list-test-cases "--test-suite=${suite}"
                  OUTPUT_VARIABLE output RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${TEST_EXECUTABLE} --list-test-cases failed (${result}):\n${output}")
  endif()
  string(REPLACE "\n" ";" lines "${output}")
  foreach(line ${lines})
    if(line STREQUAL "" OR line MATCHES "^===" OR line MATCHES [==[^\[doctest\] ]==])
      continue()
    endif()
    string(APPEND script "set_tests_properties([==[${line}]==] PROPERTIES LABELS ${suite})\n")
  endforeach()
endforeach()
file(WRITE "${OUTPUT}" "${script}")
