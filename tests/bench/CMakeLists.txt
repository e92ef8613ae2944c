# Google Benchmark stage benchmarks (not part of ctest: performance is measured, never asserted).
#   build/tests/bench/surfrec_bench --benchmark_filter=Read
set(SURFREC_BENCH_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Shared data folder for benchmarks")
add_executable(surfrec_bench io_bench.cpp recon_bench.cpp post_bench.cpp)
target_link_libraries(surfrec_bench PRIVATE surfrec::core benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(surfrec_bench PRIVATE SURFREC_BENCH_DATA="${SURFREC_BENCH_DATA}")
if(TARGET surfrec::vtk)
  target_link_libraries(surfrec_bench PRIVATE surfrec::vtk)
  target_compile_definitions(surfrec_bench PRIVATE SURFREC_HAVE_VTK=1)
endif()
if(TARGET surfrec::post)
  target_link_libraries(surfrec_bench PRIVATE surfrec::post)
  target_compile_definitions(surfrec_bench PRIVATE SURFREC_HAVE_OPENMESH=1)
endif()
if(TARGET surfrec::post)
  # The decimate step's two implementations side by side on a mesh file (scripts/bench/decimate_vs_openmesh.sh).
  add_executable(surfrec_decimate_compare decimate_compare.cpp)
  target_link_libraries(surfrec_decimate_compare PRIVATE surfrec::core surfrec::post OpenMP::OpenMP_CXX)
  target_include_directories(surfrec_decimate_compare PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # post/mesh_metrics.hpp
endif()
