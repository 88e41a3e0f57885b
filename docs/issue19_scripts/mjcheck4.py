import mujoco, numpy as np
r, Fmax, l, K = 0.13, 70.0, 0.05, 0.012
def F(s):
    x = abs(s)*l/K
    f = Fmax*(1 - (1-np.exp(-x))/x) if x > 1e-9 else Fmax*0.5*x
    return np.sign(s)*f
def run(arm, frange, v, mode, steps=300):
    fr = f'forcerange="-{frange} {frange}"' if frange else 'forcelimited="false"'
    xml = f"""<mujoco><option timestep="0.02" integrator="implicitfast" gravity="0 0 0"/>
    <worldbody><body><joint name="j" type="hinge" axis="0 1 0" armature="{arm}" damping="0.05"/>
    <geom type="sphere" size="0.13" mass="3"/></body></worldbody>
    <actuator><velocity joint="j" kv="60" {fr}/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml); d = mujoco.MjData(m)
    d.qvel[0] = v/r; d.ctrl[0] = 0.3/r; out=[]
    for k in range(steps):
        w = d.qvel[0]; vs = r*w - v; den = max(abs(r*w), abs(v), 1e-9); s = vs/den; Fs = F(s)
        if mode == "explicit":
            m.dof_damping[0] = 0.05; d.qfrc_applied[0] = -r*Fs
        else:
            cs = Fs/vs if abs(vs) > 1e-9 else Fmax*l/(2*K)/den
            m.dof_damping[0] = 0.05 + r*r*cs; d.qfrc_applied[0] = r*cs*v
        mujoco.mj_step(m, d); w = d.qvel[0]
        out.append((r*w - v)/max(abs(r*w), abs(v), 1e-9))
    out = np.array(out[-20:]); return out.min(), out.max()
for arm, frange in [(0.01, 40), (0.01, None), (0.5, 40)]:
    for v in [0.3, 0.05, 0.005]:
        res = {mode: run(arm, frange, v, mode) for mode in ["explicit", "secant_implicit"]}
        print(f"armature={arm} forcerange={frange} v={v}: " + "; ".join(f"{k} slip[{a:.3f},{b:.3f}]" for k,(a,b) in res.items()))
