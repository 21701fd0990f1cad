"""trajectory subpackage of dlc_ros."""
