# breakup::campaign: the command line, the campaign driver and its worker processes.
breakup_module(campaign DEPS breakup::io Boost::program_options Boost::filesystem Threads::Threads)
add_executable(breakup main.cpp)
target_link_libraries(breakup PRIVATE breakup::campaign breakup_warnings breakup_fp)
