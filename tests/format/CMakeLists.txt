# The format check (scripts/check-format against .clang-format): the tree passes, a copy with two
# files put out of format fails naming exactly those, and --fix repairs the copy.
foreach(mode tree misformatted_fails)
  add_test(NAME format.${mode} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format_test.sh ${PROJECT_SOURCE_DIR} ${mode})
  set_tests_properties(format.${mode} PROPERTIES LABELS unit)
endforeach()
