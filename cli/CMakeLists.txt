find_package(CLI11 REQUIRED)
add_executable(surfrec main.cpp info_command.cpp frame_command.cpp generate_command.cpp batch_command.cpp
  slurm_command.cpp cli_common.cpp console_progress.cpp)
target_link_libraries(surfrec PRIVATE surfrec::core CLI11::CLI11)
if(TARGET surfrec::vtk)
  target_link_libraries(surfrec PRIVATE surfrec::vtk)
  target_compile_definitions(surfrec PRIVATE SURFREC_HAVE_VTK=1)
endif()
install(TARGETS surfrec)
