<?xml version="1.0"?>
<package format="3">
  <name>sandswim_robots</name>
  <version>0.1.0</version>
  <description>Robot descriptions of sandswim (sand-swimming robots). Lets URDFs here use
    package://sandswim_robots/... mesh paths.</description>
  <maintainer email="sandswim@example.invalid">sandswim</maintainer>
  <license>MIT OR Apache-2.0</license>
</package>
