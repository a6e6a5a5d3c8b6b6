"""rosbag2 bags (version 9, one MCAP file): the writer the recorder uses, its crash recovery, the reader,
and the message definitions stored in them."""
