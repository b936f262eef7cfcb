# One confirmed track of the own ship's target tracker, predicted to the stamp of
# the PerceivedTraffic that carries it. What the sensors say, never the truth
# (except source SOURCE_PERFECT: the scenario's tracker is the perfect one).
# Frame: "ned" (x north, y east, angles clockwise from north, radians), SI units.

uint8 SOURCE_PERFECT = 0    # the perfect tracker: the ground truth as a track
uint8 SOURCE_AIS = 1        # updated by AIS reports only
uint8 SOURCE_RADAR = 2      # updated by radar detections only
uint8 SOURCE_FUSED = 3      # updated by both

string id                   # "track_<n>", n >= 1, never reused in a run; TrafficState.obstacles names it so
uint8 source                # one of SOURCE_*
uint32 mmsi                 # its AIS identity; 0: none
float64 north               # position north of the origin [m], NED x
float64 east                # position east of the origin [m], NED y
float64 velocity_north      # velocity over ground, north [m/s]
float64 velocity_east       # velocity over ground, east [m/s]
float64 course              # course over ground from the velocity [rad], clockwise from north, (-pi, pi]
float64 speed               # speed over ground from the velocity [m/s]
float64[16] covariance      # row-major 4 x 4 covariance over [north, east, velocity_north,
                            # velocity_east] [m^2, m^2/s, m^2/s^2]
float64 age                 # time since the track was started [s]
float64 time_since_update   # time since its last measurement [s]
float64 length              # hull length from AIS static data [m]; 0: unknown
float64 beam                # hull beam from AIS static data [m]; 0: unknown
