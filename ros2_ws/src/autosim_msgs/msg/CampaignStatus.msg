# Progress of a test campaign, one entry per (case, requirement) pair.
# Published by the test manager after every finished run (reliable, transient-local).

uint8 VERDICT_RUNNING = 0           # Algorithm 1 has not terminated yet
uint8 VERDICT_VERIFIED = 1          # min over the grid of mean - n_conf * std > 0
uint8 VERDICT_FALSIFIED = 2         # an observed robustness < 0 (counterexample found)
uint8 VERDICT_INCONCLUSIVE = 3      # the simulation budget ran out

std_msgs/Header header              # stamp = wall-clock time of the update
string campaign                     # campaign name
string[] case_names                 # case of each entry
string[] requirement_names          # requirement of each entry
uint32[] simulations                # simulations observed by this entry's verifier
float64[] min_lcb                   # current min over the grid of mean - n_conf * std [-]; NaN before the first fit
uint8[] verdicts                    # VERDICT_* of each entry
uint32 total_simulations            # simulations run in the campaign so far (valid runs)
uint32 invalid_runs                 # runs that ended INVALID (never fed to a GP)
bool done                           # true when every entry has a verdict other than RUNNING
string[] workers                    # namespace of each worker graph ("/" for one at the root, "/w0", ...)
string[] worker_runs                # run id each worker simulates ("" when it has none)
string[] held_runs                  # finished runs waiting for an earlier run to be journaled (ask order)
