# What the CA system perceives at one decision sample, when the scenario has a
# perception: block (never the truth): the own ship's measured state, the
# tracker's confirmed tracks with covariance, and the raw sensor data received
# since the previous decision sample. Published by the simulator at every
# decision sample, just before the TrafficState of the same stamp (whose
# ownship and obstacles are this message's ownship and tracks as VesselStates);
# a CA node may answer either (same stamp, same run_id).
# Frame: header.frame_id = "ned" (x north, y east, angles clockwise from
# north, radians, SI units).

std_msgs/Header header              # stamp = simulation time of the decision sample
string run_id                       # run this input belongs to
uint32 sample_index                 # index of the decision sample in the run
VesselState ownship                 # measured: GNSS position, course and speed over ground (GNSS
                                    # velocity), rate of turn (gyro); its own hull
float64 ownship_heading             # gyro heading [rad], clockwise from north
float64 ownship_speed_through_water # speed log [m/s]
Track[] tracks                      # the confirmed tracks, predicted to header.stamp, in track order
AisReport[] ais_reports             # AIS reports received since the previous decision sample (the
                                    # first input: since the run started), in order of reception
RadarScan[] radar_scans             # radar scans made since the previous decision sample, in order
bool setpoint_requested             # always true: the same request as the TrafficState of this stamp
