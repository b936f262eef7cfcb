# One sample of the simulated world, published by the simulator every step.
# Frame: header.frame_id = "ned" (x north, y east, angles clockwise from
# north, radians, SI units).

std_msgs/Header header      # stamp = simulation time of this sample (sim clock, not wall clock)
string run_id               # run this sample belongs to (matches RunEvent.run_id)
uint32 sample_index         # 0-based index of this sample within the run; consecutive, no gaps
VesselState ownship         # the vessel under test
VesselState[] obstacles     # every other vessel, in a fixed order for the whole run
bool setpoint_requested     # true: the simulator will not advance until a CourseSpeedSetpoint
                            # with header.stamp equal to this header.stamp arrives (lock-step)
