# controls.yaml: axis mapping of rtbush-drive (--controls FILE). Axis indices are SDL joystick
# axes: run `rtbush-drive --calibrate` and move each control to see which axis moves and its raw
# range (-32768..32767). The built-in defaults are these values (an XInput-style gamepad: left
# stick x steers, right trigger throttle, left trigger brake).
#
# Per axis: axis (index, -1 = unmapped), invert (flip the raw sign first), dead_zone (fraction
# of travel read as 0), curve (exponent on the travel past the dead zone; > 1 is finer near the
# centre), gain (multiplies, then clamped to full scale).
# steering.max_angle_rad: hand-wheel angle at full deflection (positive left; the server's lock
# is 7.85 rad; a 900-degree wheel would use 7.85 with curve 1).
# Pedals: range full (raw -1..1 is 0..1, triggers) or half (raw 0..1 is 0..1, negative ignored).
device: ""            # substring of the joystick's name; "" = the first joystick
steering:
  axis: 0
  invert: true        # SDL: stick right is positive; rtbush: positive steers left
  dead_zone: 0.05
  gain: 1.0
  curve: 1.5
  max_angle_rad: 1.5
throttle:
  axis: 5
  invert: false
  range: full
  dead_zone: 0.02
  gain: 1.0
  curve: 1.0
brake:
  axis: 4
  invert: false
  range: full
  dead_zone: 0.02
  gain: 1.0
  curve: 1.0
keyboard:
  steer_rate: 2.0     # rad/s of hand wheel while left or right is held
  return_time: 0.25   # s, time constant of the return to centre when released
  max_angle_rad: 1.5
  pedal_rate: 4.0     # 1/s, up (throttle) and down (brake) ramp
