# Kinematic state of one vessel.
# Frame: local NED tangent plane ("ned"): x = north, y = east, origin at the
# scenario origin. Angles are clockwise from north, in radians. SI units.
# Course equals heading (no sideslip, no current).

string id           # vessel identifier, e.g. "ownship" or "obstacle_0"
float64 north       # position north of the origin [m], NED x
float64 east        # position east of the origin [m], NED y
float64 course      # course over ground [rad], clockwise from north, wrapped to (-pi, pi]
float64 speed       # speed over ground [m/s], >= 0
float64 yaw_rate    # rate of change of course [rad/s], positive = turning to starboard
float64 length      # hull length overall [m], used for contact (collision) detection
float64 beam        # hull beam [m], used for contact (collision) detection
