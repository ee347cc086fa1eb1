<?xml version="1.0"?>
<package format="2">
  <name>w2s_drake_models</name>
  <version>0.1.0</version>
  <description>Robot model files and trained weights shipped with w2s_drake.</description>
  <maintainer email="w2s@example.org">w2s_drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
