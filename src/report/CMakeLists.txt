# The experiment (plan, predictor cache, the local process pool, evaluation,
# report) and the reports of finished runs: the paper's Tables 2 and 3 over seeds, the crash
# causes from the reflections, Figure 4 (gnuplot).
sarad_library(sarad_report tables.cpp crashes.cpp figure.cpp plan.cpp slurm.cpp experiment.cpp)
target_link_libraries(sarad_report PUBLIC sarad_train sarad_safety PRIVATE nlohmann_json::nlohmann_json)
