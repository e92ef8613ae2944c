find_package(CLI11 REQUIRED)
add_executable(surfrec main.cpp info_command.cpp frame_command.cpp generate_command.cpp batch_command.cpp post_command.cpp
  slurm_command.cpp config_command.cpp cli_common.cpp console_progress.cpp)
target_link_libraries(surfrec PRIVATE surfrec::core surfrec::components CLI11::CLI11)
install(TARGETS surfrec)
# CLI11 and nlohmann/json are most of each command's compile time: parse them once.
target_precompile_headers(surfrec PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <filesystem> <string> <vector>)
