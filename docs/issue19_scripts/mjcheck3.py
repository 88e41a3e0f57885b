import mujoco, numpy as np
xml = """<mujoco><option timestep="0.02" integrator="implicitfast" gravity="0 0 0"/>
<worldbody><body><joint name="j" type="hinge" axis="0 1 0" armature="0.01" damping="0.05"/>
<geom type="sphere" size="0.13" mass="3"/></body></worldbody>
<actuator><velocity joint="j" kv="60" forcerange="-40 40"/></actuator></mujoco>"""
m = mujoco.MjModel.from_xml_string(xml)
r, Fmax, l, K = 0.13, 70.0, 0.05, 0.012
def F(s):
    x = abs(s)*l/K
    f = Fmax*(1 - (1-np.exp(-x))/x) if x > 1e-9 else Fmax*0.5*x
    return np.sign(s)*f
for v in [0.3, 0.05, 0.005]:
    for wcmd in [0.3/r]:
        for mode in ["explicit", "secant_implicit"]:
            d = mujoco.MjData(m); d.qvel[0] = v/r; d.ctrl[0] = wcmd; out=[]
            m.dof_damping[0] = 0.05
            for k in range(200):
                w = d.qvel[0]; vs = r*w - v; s = vs/max(abs(r*w), abs(v), 1e-9)
                Fs = F(s)
                if mode == "explicit":
                    d.qfrc_applied[0] = -r*Fs
                else:
                    cs = Fs/vs if abs(vs) > 1e-9 else Fmax*l/(2*K)/max(abs(r*w), abs(v), 1e-9)
                    m.dof_damping[0] = 0.05 + r*r*cs
                    d.qfrc_applied[0] = r*cs*v
                mujoco.mj_step(m, d)
                w = d.qvel[0]; out.append((r*w - v)/max(abs(r*w), abs(v), 1e-9))
            out = np.array(out)
            print(f"v={v:5.3f} {mode:16s} slip last10 min/max = {out[-10:].min():.4f}/{out[-10:].max():.4f}")
d = mujoco.MjData(m); v=0.05; d.qvel[0]=v/r; d.ctrl[0]=0.3/r; m.dof_damping[0]=0.05
for k in range(12):
    w=d.qvel[0]; vs=r*w-v; s=vs/max(abs(r*w),abs(v)); d.qfrc_applied[0]=-r*F(s)
    mujoco.mj_step(m,d); print(k, round(w,3), round(s,3), round(d.actuator_force[0],2), round(d.qfrc_applied[0],2))
