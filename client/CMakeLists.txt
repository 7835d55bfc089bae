add_executable(covplan
  cli/main.cc
  cli/convert_command.cc
  cli/generate_command.cc
  cli/model_flags.cc
  cli/progress_printer.cc
  cli/viewpoint_flags.cc
  cli/viewpoints_command.cc
  cli/plan_command.cc
)
target_include_directories(covplan PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan PRIVATE covplan_plan covplan_model CLI11::CLI11 absl::str_format)
