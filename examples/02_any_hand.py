"""02 — Any hand, any controller: host the IH2 Azzurra (5 motors) in a session, close it on
the mug with a discrete intent, and read its registry entry and controller declaration.

Run: .venv/bin/python examples/02_any_hand.py
"""

from server.session import Session
from sim.hands import get_hand, hand_names
from wire.commands import parse_command

print("hands:", hand_names())
ih2 = get_hand("ih2")
for m in ih2.motors:
    print(
        f"  {m.name:>15}: N {m.gear_ratio:g}, I_max {m.current_limit:.2f} A, {m.holding_torque} Nm"
    )

s = Session("mug", hand="ih2")  # the hand's default controller: "position"
spec = s.controller_spec
print("controller:", spec.name, "modes", spec.modes, "params", [p.name for p in spec.params])
s.apply(parse_command("arm", {"segment": "approach", "params": {"duration": 3.0}}))
for _ in range(3200):  # 3.2 s: the arm brings the open hand around the mug
    s.tick()
s.apply(parse_command("intent", {"action": "close", "grasp": "power"}))
for _ in range(1500):
    s.tick()
snap = s.snapshot()
print("motor q [rad]:", snap["motor"]["q"])
print("grip force [N]:", snap["object"]["grip_force"])
try:  # commands are checked against the live hand: motor 5 does not exist
    s.apply(parse_command("controller", {"references": [{"motor": 5, "q": 1.0}]}))
except ValueError as exc:
    print("rejected:", exc)
