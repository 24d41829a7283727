<?xml version="1.0"?>
<package format="2">
  <name>drakegrasp</name>
  <version>0.1.0</version>
  <description>Models of the drakegrasp cell: Puma 762 arm, nine-axis hand, table, parts.</description>
  <maintainer email="drakegrasp@example.com">drakegrasp</maintainer>
  <license>BSD-3-Clause</license>
</package>
