from wr import perf
import numpy as np
W=183*3.721/6; r=0.13; b=0.16
soils={
 'Zhou2014 soil1 (phi=30 assumed)':dict(n=1.1,kc=180.2e3,kphi=7130e3,c=1.5e3,phi_deg=30,K=0.015,c1=0.43,c2=0.32),
 'Zhou2014 ripple (phi=30 assumed)':dict(n=1.4,kc=5.2e3,kphi=5019e3,c=0.25e3,phi_deg=30,K=0.025,c1=0.18,c2=0.32),
 'Zhou2014 ripple (phi=18, Viking drift)':dict(n=1.4,kc=5.2e3,kphi=5019e3,c=0.25e3,phi_deg=18,K=0.025,c1=0.18,c2=0.32),
}
for name,p in soils.items():
    print(name)
    for s in [0.0,0.1,0.2,0.3,0.4,0.6,0.8]:
        z,DP,T,t1=perf(s,W,r,b,**p)
        print(f"  s={s:4.2f} z={z*1000:6.1f}mm DP/W={DP/W:+.3f} T={T:5.2f}Nm")
