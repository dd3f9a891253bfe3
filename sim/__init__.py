"""MuJoCo plant: 7-DoF arm, soft underactuated hand, objects and simulated haptic devices."""
