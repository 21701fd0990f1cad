"""recording subpackage of dlc_ros."""
