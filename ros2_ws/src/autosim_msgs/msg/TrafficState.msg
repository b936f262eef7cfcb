# What the CA system is given at one sample: published by the simulator at
# every CA decision sample (setpoint_requested = true), and at every sample
# only with its parameter traffic_every_sample (the 1.x behaviour). The truth
# of every sample travels on sim/truth (TruthBatch), never here.
# Without perception (no perception: block in the scenario) ownship and
# obstacles are the truth. With perception they are *perceived*: ownship is
# the own ship's measured state and obstacles are the confirmed tracks
# (VesselState id "track_<n>", yaw_rate 0, length/beam from AIS static data
# or the tracker's assumed hull); their number may change during the run.
# Frame: header.frame_id = "ned" (x north, y east, angles clockwise from
# north, radians, SI units).

std_msgs/Header header      # stamp = simulation time of this sample (sim clock, not wall clock)
string run_id               # run this sample belongs to (matches RunEvent.run_id)
uint32 sample_index         # 0-based index of this sample within the run (of every sample, published or not)
VesselState ownship         # the vessel under test (measured, with perception)
VesselState[] obstacles     # without perception: every other vessel, in a fixed order for the whole
                            # run; with perception: the confirmed tracks, in track order
bool setpoint_requested     # true: the simulator will not advance until a CourseSpeedSetpoint
                            # with header.stamp equal to this header.stamp arrives (lock-step)
