"""core subpackage of dlc_ros."""
