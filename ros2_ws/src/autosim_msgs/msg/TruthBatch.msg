# The true world at consecutive samples of a run, published by the simulator at
# a CA decision sample (or every few decisions: its parameter truth_batch_period)
# and at the run's end: every sample since the previous batch, the current one
# included. The batches of a run hold each of its samples exactly once, in
# order; the STL monitor scores them, the recorder keeps them.
# Frame: header.frame_id = "ned" (x north, y east, angles clockwise from north,
# radians, SI units).

std_msgs/Header header              # stamp = simulation time of the batch's last sample
string run_id                       # run these samples belong to (matches RunEvent.run_id)
uint32 first_sample_index           # sample index of the batch's first sample; the others follow
builtin_interfaces/Time[] stamps    # simulation time of each sample (n of them), exact
string[] vessel_ids                 # every vessel (V of them): the own ship first, then the
                                    # obstacles in the scenario's fixed order
float64[] lengths                   # hull length overall of each vessel [m]
float64[] beams                     # hull beam of each vessel [m]
float64[] states                    # row-major (n, V, 5): north [m], east [m], course over ground
                                    # [rad], speed over ground [m/s], rate of turn [rad/s]
float64[] headings                  # row-major (n, V): heading [rad]; empty when every heading
                                    # equals the course over ground (a scenario without environment)
