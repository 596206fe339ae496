# scripts/campaign (docs/campaigns.md, issue 18): campaign-file errors, and a real Dask cluster on
# this machine (a dask-scheduler and two dask-worker processes on a local port): the table equals
# the local run's bit for bit, a refused task is reported, a stopped run resumes, a killed worker
# loses nothing. Needs python3-distributed (scripts/setup installs it).
if(NOT TARGET hddsim)
  return()
endif()
add_test(NAME campaign.file_errors
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dask_cluster_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:hddsim> ${CMAKE_CURRENT_BINARY_DIR}/file_errors file)
add_test(NAME campaign.dask_cluster
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dask_cluster_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:hddsim> ${CMAKE_CURRENT_BINARY_DIR}/dask_cluster cluster)
set_tests_properties(campaign.file_errors PROPERTIES LABELS campaign TIMEOUT 120)
set_tests_properties(campaign.dask_cluster PROPERTIES LABELS campaign TIMEOUT 300)
