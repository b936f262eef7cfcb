# Online STL robustness after each sample of one TruthBatch, streamed by the
# monitor once per batch. Robustness values are normalized (Table 2 of
# Torben et al.), so they lie in [-1, 1].

std_msgs/Header header          # stamp = simulation time of the batch's last sample
string run_id                   # run being scored
uint32 first_sample_index       # sample index of the first row; the others follow
builtin_interfaces/Time[] stamps  # simulation time of each row's sample (n of them), as in the batch
string[] requirement_names      # e.g. ["safety", "mission", "colreg"] (R of them)
float64[] robustness            # row-major (n, R): robustness at t = 0 of the trace received so far
                                # after each sample, per requirement [-]
float64[] lower                 # row-major (n, R): lower end of the robust-satisfaction interval [-]
float64[] upper                 # row-major (n, R): upper end of the robust-satisfaction interval [-]
