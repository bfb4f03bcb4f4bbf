"""Servo and ADCS controllers (installed as ``adcs_mj.controllers``)."""
