"""nodes subpackage of dlc_ros."""
