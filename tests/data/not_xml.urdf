<?xml version="1.0"?>
<robot name="bad"><link name="base_link"><inertial><mass value="1"/>
