# Bash-driven tests of the workflow scripts (scripts/*.sh) with the real
# colmap binary. Each script gets the deepaat binary and a work folder;
# workflow_reconstruct_sample leaves the sample workspace the batch and
# benchmark tests read (fixture sample_workspace).
set(workflow_work_dir ${CMAKE_CURRENT_BINARY_DIR}/work)

function(deepaat_add_script_test name script)
  add_test(NAME ${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:deepaat> ${workflow_work_dir})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 LABELS e2e ${ARGN})
endfunction()

deepaat_add_script_test(workflow_usage usage_test.sh)
deepaat_add_script_test(workflow_library_logging library_logging_test.sh)
deepaat_add_script_test(workflow_format format_test.sh SKIP_RETURN_CODE 77)
deepaat_add_script_test(workflow_reconstruct_sample reconstruct_sample_test.sh
                        FIXTURES_SETUP sample_workspace)
deepaat_add_script_test(workflow_batch batch_test.sh
                        FIXTURES_REQUIRED sample_workspace)
deepaat_add_script_test(workflow_bench_vs_colmap bench_test.sh
                        FIXTURES_REQUIRED sample_workspace)
deepaat_add_script_test(workflow_training_corpus corpus_test.sh SKIP_RETURN_CODE 77)
deepaat_add_script_test(workflow_fetch_corpus_sources fetch_sources_test.sh)
# The -DDEEPAAT_WITH_TORCH=OFF configuration, built from the compiler cache.
deepaat_add_script_test(workflow_notorch_build notorch_build_test.sh
                        FIXTURES_REQUIRED sample_workspace SKIP_RETURN_CODE 77 TIMEOUT 900)
deepaat_add_script_test(workflow_train_randomized train_randomized_test.sh)
deepaat_add_script_test(workflow_validation_surveys validation_surveys_test.sh)
