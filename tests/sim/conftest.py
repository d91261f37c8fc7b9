"""A tiny two-footed MJCF with the sensor naming convention of the real models, for simulator-side tests."""

from __future__ import annotations

import mujoco
import pytest

TINY_BIPED = """
<mujoco model="tiny_biped">
  <option timestep="0.002" integrator="implicitfast"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1" friction="0.8"/>
    <body name="torso" pos="0 0 0.10">
      <freejoint name="root"/>
      <geom name="torso_box" type="box" size="0.05 0.08 0.05" pos="0 0 0.06" mass="3"/>
      <site name="imu" pos="0 0 0.05"/>
      <body name="l_foot" pos="0 0.05 0">
        <joint name="LAnkleRoll" type="hinge" axis="1 0 0" range="-0.5 0.5" damping="0.5" armature="0.01"/>
        <geom name="l_sole_box" type="box" size="0.05 0.025 0.005" pos="0 0 -0.045" mass="0.2"/>
        <site name="l_sole" pos="0 0 -0.05"/>
        <site name="LFsrFL" type="box" size="0.012 0.012 0.008" pos="0.05 0.025 -0.05"/>
        <site name="LFsrFR" type="box" size="0.012 0.012 0.008" pos="0.05 -0.025 -0.05"/>
        <site name="LFsrRL" type="box" size="0.012 0.012 0.008" pos="-0.05 0.025 -0.05"/>
        <site name="LFsrRR" type="box" size="0.012 0.012 0.008" pos="-0.05 -0.025 -0.05"/>
      </body>
      <body name="r_foot" pos="0 -0.05 0">
        <joint name="RAnkleRoll" type="hinge" axis="1 0 0" range="-0.5 0.5" damping="0.5" armature="0.01"/>
        <geom name="r_sole_box" type="box" size="0.05 0.025 0.005" pos="0 0 -0.045" mass="0.2"/>
        <site name="r_sole" pos="0 0 -0.05"/>
        <site name="RFsrFL" type="box" size="0.012 0.012 0.008" pos="0.05 0.025 -0.05"/>
        <site name="RFsrFR" type="box" size="0.012 0.012 0.008" pos="0.05 -0.025 -0.05"/>
        <site name="RFsrRL" type="box" size="0.012 0.012 0.008" pos="-0.05 0.025 -0.05"/>
        <site name="RFsrRR" type="box" size="0.012 0.012 0.008" pos="-0.05 -0.025 -0.05"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="LAnkleRoll" joint="LAnkleRoll" kp="40" forcerange="-10 10"/>
    <position name="RAnkleRoll" joint="RAnkleRoll" kp="40" forcerange="-10 10"/>
  </actuator>
  <sensor>
    <jointpos name="LAnkleRoll_pos" joint="LAnkleRoll"/>
    <jointpos name="RAnkleRoll_pos" joint="RAnkleRoll"/>
    <jointvel name="LAnkleRoll_vel" joint="LAnkleRoll"/>
    <jointvel name="RAnkleRoll_vel" joint="RAnkleRoll"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <touch name="LFsrFL" site="LFsrFL"/> <touch name="LFsrFR" site="LFsrFR"/>
    <touch name="LFsrRL" site="LFsrRL"/> <touch name="LFsrRR" site="LFsrRR"/>
    <touch name="RFsrFL" site="RFsrFL"/> <touch name="RFsrFR" site="RFsrFR"/>
    <touch name="RFsrRL" site="RFsrRL"/> <touch name="RFsrRR" site="RFsrRR"/>
    <contact name="l_foot_contact" subtree1="l_foot" geom2="floor" data="found force torque pos" reduce="netforce"/>
    <contact name="r_foot_contact" subtree1="r_foot" geom2="floor" data="found force torque pos" reduce="netforce"/>
  </sensor>
</mujoco>
"""


@pytest.fixture
def tiny_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(TINY_BIPED)
