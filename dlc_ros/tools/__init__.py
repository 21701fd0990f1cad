"""tools subpackage of dlc_ros."""
