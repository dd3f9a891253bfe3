"""01 — Close the SoftHand on the mug with a constant current and print what the sensors see.

Run: .venv/bin/python examples/01_close_hand.py
"""

from sim.plant import Plant
from sim.scene import SceneConfig

plant = Plant(SceneConfig(object_name="mug"))
plant.start_segment("approach")  # side grasp: thumb behind the mug, fingers around it
plant.step(int(3.0 / plant.dt))
plant.set_motor_current(1.5)  # [A]; the limit is plant.motor.current_limit
plant.step(int(1.5 / plant.dt))

frame, truth = plant.read_sensors(), plant.truth()
print(f"motor angle {frame.motor_angle[0]:.3f} rad, current {frame.motor_current[0]:.2f} A")
print(f"tendon tension {truth.tendon_tension[0]:.1f} N, grip force {truth.object_grip_force:.1f} N")
for finger, ft in frame.ft.items():
    print(f"{finger:>6}: Fn {ft.fn:.2f} N  Ft {ft.ft:.2f} N  tau {ft.tau * 1e3:.2f} mNm")
print("FSR:", {k: round(v, 1) for k, v in frame.fsr.items()})
print(plant.object_status())
