import mujoco, numpy as np
xml = """<mujoco><option timestep="0.02" integrator="implicitfast" gravity="0 0 0"/>
<worldbody><body><joint name="j" type="hinge" axis="0 1 0" armature="0.01"/>
<geom type="sphere" size="0.13" mass="3"/></body></worldbody></mujoco>"""
m = mujoco.MjModel.from_xml_string(xml); 
print("mujoco", mujoco.__version__, "I_eff", m.dof_M0[0] if hasattr(m,'dof_M0') else None)
c = 20.0  # N m s, soil-like damping, h*c/I ~ 13
for mode in ["explicit_qfrc", "implicit_dof_damping"]:
    d = mujoco.MjData(m); d.qvel[0] = 1.0
    m.dof_damping[0] = 0.0
    hist=[]
    for k in range(10):
        if mode == "explicit_qfrc":
            d.qfrc_applied[0] = -c * d.qvel[0]
        else:
            m.dof_damping[0] = c   # changed at run time, before the step
        mujoco.mj_step(m, d); hist.append(d.qvel[0])
    print(mode, np.round(hist, 4))
# linearised split: F(w) = -Tmax*tanh(w/w0); explicit part + implicit tangent damping
Tmax, w0 = 9.0, 0.05
d = mujoco.MjData(m); d.qvel[0] = 1.0; hist=[]
for k in range(15):
    w = d.qvel[0]; T = -Tmax*np.tanh(w/w0); dTdw = -Tmax/w0/np.cosh(w/w0)**2
    m.dof_damping[0] = -dTdw
    d.qfrc_applied[0] = T - dTdw*w      # = T + damping*w, cancels MuJoCo's -damping*w at t
    mujoco.mj_step(m, d); hist.append(d.qvel[0])
print("split tanh", np.round(hist, 4))
d = mujoco.MjData(m); d.qvel[0] = 1.0; hist=[]; m.dof_damping[0]=0
for k in range(15):
    w = d.qvel[0]; d.qfrc_applied[0] = -Tmax*np.tanh(w/w0); mujoco.mj_step(m, d); hist.append(d.qvel[0])
print("explicit tanh", np.round(hist, 4))
