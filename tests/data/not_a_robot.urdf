<mujoco model="not_a_urdf"/>
