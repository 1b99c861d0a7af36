# Placeholder until the analysis library lands (issue 6).
add_library(natlab_analysis INTERFACE)
add_library(natlab::analysis ALIAS natlab_analysis)
