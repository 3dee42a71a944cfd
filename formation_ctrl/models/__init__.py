"""Robot models: import a differential-drive URDF, map it onto [Do2008]'s parameters,
build the equivalent MJCF robot with MjSpec and write a menagerie-style model folder."""
