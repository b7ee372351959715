# Sent by profile_ingest on /railprof/measurement_ack after a measurement has been committed to the
# campaign store (or rejected). A measurement that was acknowledged with stored=true survives a
# crash of the node.

std_msgs/Header header
string measurement_id
string kind                            # "rail_profile", "wheel_profile", "track_irregularity", ...
bool stored                            # committed to the store (now or earlier)
bool duplicate                         # the store already had this measurement id
string message                         # why it was rejected; when stored, how many laser dropouts
                                       # (NaN z) were dropped, or ""
