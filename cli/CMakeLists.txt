find_package(CLI11 REQUIRED)
add_executable(surfrec main.cpp info_command.cpp frame_command.cpp generate_command.cpp batch_command.cpp
  slurm_command.cpp config_command.cpp cli_common.cpp console_progress.cpp)
target_link_libraries(surfrec PRIVATE surfrec::core surfrec::components CLI11::CLI11)
install(TARGETS surfrec)
