"""report subpackage of dlc_ros."""
