"""rosbag2 bags (version 9, one MCAP file): the writer the recorder uses, its crash recovery, the reader,
and the message definitions stored in them."""

# metadata.yaml custom_data keys navloop writes: the scenario epoch (ISO text, GPS scale), the scenario
EPOCH_KEY = "navloop.epoch"
SCENARIO_KEY = "navloop.scenario"
