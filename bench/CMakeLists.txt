foreach(b field_bench prss_bench)
  add_executable(${b} ${b}.cc)
  target_link_libraries(${b} PRIVATE privauction_core benchmark::benchmark)
endforeach()
