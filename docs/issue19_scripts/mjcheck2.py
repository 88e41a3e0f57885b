import mujoco, numpy as np
xml = """<mujoco><option timestep="0.02" integrator="implicitfast" gravity="0 0 0"/>
<worldbody><body><joint name="j" type="hinge" axis="0 1 0" armature="0.01"/>
<geom type="sphere" size="0.13" mass="3"/></body></worldbody></mujoco>"""
m = mujoco.MjModel.from_xml_string(xml)
Tmax, w0 = 9.0, 0.05
d = mujoco.MjData(m); d.qvel[0] = 1.0; hist=[]
for k in range(15):
    w = d.qvel[0]; T = -Tmax*np.tanh(w/w0)
    m.dof_damping[0] = (-T/w) if abs(w) > 1e-9 else Tmax/w0   # secant damper
    d.qfrc_applied[0] = 0.0
    mujoco.mj_step(m, d); hist.append(d.qvel[0])
print("secant tanh", np.round(hist, 5))
# Janosi-Hanamoto slip torque: wheel driven by constant torque, hub ground speed v fixed
r, v, Fmax, l, K, tau = 0.13, 0.05, 70.0, 0.05, 0.012, 5.0
def F(s):
    x = s*l/K
    return Fmax*(1 - (1-np.exp(-x))/x) if x > 1e-9 else Fmax*0.5*x
def slip(w, veps=0.0):
    rw = r*w
    return (rw - v)/max(abs(rw), abs(v), veps)
for mode in ["explicit", "secant_implicit"]:
    d = mujoco.MjData(m); d.qvel[0] = v/r; hist=[]
    m.dof_damping[0] = 0
    for k in range(100):
        w = d.qvel[0]; s = slip(w); Fs = F(s) if s >= 0 else -F(-s)
        vs = r*w - v
        if mode == "explicit":
            d.qfrc_applied[0] = tau - r*Fs
        else:
            cs = Fs/vs if abs(vs) > 1e-6 else Fmax*l/(2*K)/max(r*w, v)  # N s/m, F = cs*vs
            m.dof_damping[0] = r*r*cs          # implicit part  -r^2 cs w
            d.qfrc_applied[0] = tau + r*cs*v   # explicit part  +r cs v
        mujoco.mj_step(m, d); hist.append(slip(d.qvel[0]))
    print(mode, "slip after 1,2,5,10,50,100 steps:", np.round([hist[i] for i in (0,1,4,9,49,99)], 4))
# exact steady state
from math import isclose
lo, hi = 0.0, 0.999
for _ in range(60):
    s = 0.5*(lo+hi)
    if r*F(s) < tau: lo = s
    else: hi = s
print("steady-state slip (r F(s) = tau):", round(s, 4))
