# Online STL robustness of the run so far, streamed by the monitor after every sample.
# Robustness values are normalized (Table 2 of Torben et al.), so they lie in [-1, 1].

std_msgs/Header header          # stamp = simulation time of the sample just scored
string run_id                   # run being scored
uint32 sample_index             # index of the sample just scored
string[] requirement_names      # e.g. ["safety", "mission", "colreg"]
float64[] robustness            # robustness at t = 0 of the trace received so far, per requirement [-]
float64[] lower                 # lower end of the robust-satisfaction interval (any continuation), per requirement [-]
float64[] upper                 # upper end of the robust-satisfaction interval (any continuation), per requirement [-]
