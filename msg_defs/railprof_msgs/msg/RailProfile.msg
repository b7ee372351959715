# One rail-head cross-section profile at one chainage of a section: measured (raw or cleaned)
# or a target/nominal profile.
#
# Profile frame (railprof_core.frames, docs/frames.md), the same for left and right rails:
#   y_mm  lateral, positive towards the FIELD side (away from the track centre line)
#   z_mm  vertical, positive DOWNWARD (into the rail head)
#   origin at the crown of the head (top of the head on its axis of symmetry), z = 0 there
# y_mm is strictly increasing; y_mm and z_mm have the same length (>= 3). Millimetres, not metres.
# Non-finite values: y_mm must always be finite. NaN z_mm is a laser dropout only in a RAW profile
# published on a profile topic (profile_ingest, bags): up to 20 % are dropped and counted in the
# MeasurementAck message ("N laser dropout(s) (NaN z) dropped"). Anywhere else (CLEANED/TARGET
# stages, every service request) a non-finite y_mm or z_mm is refused (ack stored=false, service
# success=false) with a message naming the field and the index, e.g. "z_mm[12] is nan".

# side: which rail, looking in the running direction (0 = not set; rejected by profile_ingest)
uint8 LEFT=1
uint8 RIGHT=2

# role: the rail's place in its section (0 = unknown; derived from SectionInfo.radius_m and side)
uint8 TANGENT=1     # rail of a tangent (straight) section
uint8 HIGH=2        # outer (high) rail of a curve
uint8 LOW=3         # inner (low) rail of a curve

# stage: what processing the points have had
uint8 RAW=0         # as measured (device output)
uint8 CLEANED=1     # NaN/duplicates/outliers removed, gaps flagged, aligned to the nominal shape
uint8 TARGET=2      # a designed (grinding target) or nominal profile, not a measurement

std_msgs/Header header      # stamp: time of measurement; frame_id: the device or "rail_profile"
string measurement_id       # unique per measurement; a re-sent message with the same id is a duplicate
string section_id           # the section (curve or tangent) the profile belongs to, see SectionInfo
float64 chainage_m          # position along the line, m
uint8 side                  # LEFT or RIGHT
uint8 role                  # TANGENT, HIGH or LOW (0 = unknown)
uint8 stage                 # RAW, CLEANED or TARGET
float64[] y_mm              # lateral coordinates, mm, strictly increasing, finite
float64[] z_mm              # vertical coordinates, mm, positive down (NaN: see above)
float64 inclination         # rail inclination (tangent, e.g. 0.025 for 1:40) still to be applied to
                            # these points when laying the rail; 0 when the data already include it
string nominal_profile      # nominal rail profile the measurement is compared with, e.g. "60E1"
string device               # measuring device and serial, e.g. "MiniProf BT 2127"
