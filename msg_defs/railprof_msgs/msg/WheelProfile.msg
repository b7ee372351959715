# One wheel tread profile (measured at the depot or nominal) of one wheel of a wheelset.
#
# Profile frame (railprof_core.frames):
#   y_mm  lateral, positive towards the FIELD side (outwards from the wheelset centre)
#   z_mm  vertical, positive DOWNWARD (towards the flange tip)
#   origin on the nominal rolling circle, 70 mm from the flange back (flange back at y = -70),
#   z = 0 on the rolling circle
# y_mm is strictly increasing; y_mm and z_mm have the same length (>= 3). Millimetres, not metres.
# Non-finite values: y_mm must always be finite. NaN z_mm is a laser dropout only in a RAW profile
# published on a profile topic (profile_ingest, bags): up to 20 % are dropped and counted in the
# MeasurementAck message ("N laser dropout(s) (NaN z) dropped"). Anywhere else (CLEANED/TARGET
# stages, every service request) a non-finite y_mm or z_mm is refused (ack stored=false, service
# success=false) with a message naming the field and the index, e.g. "z_mm[12] is nan".

# side: which wheel of the wheelset, looking in the running direction (0 = not set)
uint8 LEFT=1
uint8 RIGHT=2

std_msgs/Header header      # stamp: time of measurement; frame_id: the device or "wheel_profile"
string measurement_id       # unique per measurement; a re-sent message with the same id is a duplicate
string vehicle              # vehicle (car) number, e.g. "7216"
string wheelset             # wheelset (axle) id or position in the vehicle, e.g. "1" .. "4"
uint8 side                  # LEFT or RIGHT
float64[] y_mm              # lateral coordinates, mm, strictly increasing, finite
float64[] z_mm              # vertical coordinates, mm, positive down (NaN: see above)
float64 diameter_mm         # rolling-circle diameter, mm (e.g. 840.0)
float64 distance_run_km     # distance run since the last re-profiling, km (0 = unknown)
string nominal_profile      # nominal wheel profile, e.g. "S1002", "LM"
string device               # measuring device and serial
