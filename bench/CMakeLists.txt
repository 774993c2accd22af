# Google Benchmark executables (`make bench` runs every build/bin/bench_* through deploy/bench.sh).
# Not part of `make test`. See BENCHMARKS.md for what each measures against Kia et al. Table I.
function(coopnav_add_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  target_compile_options(${name} PRIVATE ${COOPNAV_WARNINGS})
endfunction()

coopnav_add_bench(bench_estimators coopnav_estimation coopnav_convert coopnav_models)
coopnav_add_bench(bench_team coopnav_protocol coopnav_sim coopnav_io coopnav_estimation)
coopnav_add_bench(bench_graph coopnav_graph)

# Fixed workload for callgrind (not run by `make bench`: no bench_ prefix).
add_executable(profile_hot_paths profile_hot_paths.cpp)
target_link_libraries(profile_hot_paths PRIVATE coopnav_estimation coopnav_convert coopnav_models)
target_compile_options(profile_hot_paths PRIVATE ${COOPNAV_WARNINGS} -g)
# Hash of every estimate of an in-process run: before/after check that a speed change altered no bit.
add_executable(estimate_digest estimate_digest.cpp)
target_link_libraries(estimate_digest PRIVATE coopnav_protocol coopnav_sim coopnav_io coopnav_estimation coopnav_vio_sim)
target_compile_options(estimate_digest PRIVATE ${COOPNAV_WARNINGS})
add_executable(cec_vio_accuracy cec_vio_accuracy.cpp)
target_link_libraries(cec_vio_accuracy PRIVATE coopnav_vio_sim coopnav_io)
target_compile_options(cec_vio_accuracy PRIVATE ${COOPNAV_WARNINGS})
add_executable(disc_vio_accuracy disc_vio_accuracy.cpp)
target_link_libraries(disc_vio_accuracy PRIVATE coopnav_vio_sim coopnav_io CLI11::CLI11)
target_compile_options(disc_vio_accuracy PRIVATE ${COOPNAV_WARNINGS})
add_executable(vio_paper_tables vio_paper_tables.cpp)
target_link_libraries(vio_paper_tables PRIVATE coopnav_vio_sim coopnav_io CLI11::CLI11)
target_compile_options(vio_paper_tables PRIVATE ${COOPNAV_WARNINGS})
# Indelman et al. (IJRR 2012) section 7.2: the two-robot formation Monte Carlo (common/graph/formation.hpp).
add_executable(graph_formation graph_formation.cpp)
target_link_libraries(graph_formation PRIVATE coopnav_graph coopnav_stats CLI11::CLI11)
target_compile_options(graph_formation PRIVATE ${COOPNAV_WARNINGS})
# Visual front end on the EuRoC clip (docs/FRONTEND.md): per-stage time per frame, cross-robot matching per pair.
coopnav_add_bench(bench_frontend coopnav_frontend coopnav_datasets)
target_compile_definitions(bench_frontend PRIVATE COOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The image renderer of the VIO simulator (docs/RENDER.md): time per frame.
coopnav_add_bench(bench_render coopnav_render coopnav_vio_sim)
target_compile_definitions(bench_render PRIVATE COOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# VIO Monte Carlo on rendered images beside ideal measurements, with the front end's scores (docs/IMAGES.md).
add_executable(rendered_vio_figures rendered_vio_figures.cpp)
target_link_libraries(rendered_vio_figures PRIVATE coopnav_rendered_vio coopnav_vio_sim coopnav_io CLI11::CLI11)
target_compile_options(rendered_vio_figures PRIVATE ${COOPNAV_WARNINGS})
