# prism_stats: descriptive statistics and the paired tests the results report.
# Student t and binomial tail probabilities come from GSL.
find_package(GSL REQUIRED)
add_library(prism_stats STATIC stats.cc)
target_include_directories(prism_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_stats PUBLIC GSL::gsl)
