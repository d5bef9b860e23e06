<?xml version="1.0"?>
<!-- Registers this folder as the ROS-style package "srnn_drake", so Drake's
     parser resolves package://srnn_drake/... from the installed wheel
     (srnn_drake/models/) without any network access. -->
<package format="2">
  <name>srnn_drake</name>
  <version>0.1.0</version>
  <description>Robot and scene models of srnn_drake: a KUKA LWR 4+ written from published numbers.</description>
  <maintainer email="srnn-drake@example.invalid">srnn_drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
