import numpy as np
def perf(s, W, r, b, n, kc, kphi, c, phi_deg, K, c1, c2, lam=0.0, N=400):
    phi=np.radians(phi_deg); k=kc/b+kphi
    def forces(t1):
        t2=-np.arccos(1-lam*(1-np.cos(t1))) if lam>0 else 0.0
        tm=(c1+c2*s)*t1
        th=np.linspace(t2,t1,N)
        front=th>=tm
        sig=np.empty_like(th)
        sig[front]=k*(r*(np.cos(th[front])-np.cos(t1)))**n
        eq=t1-(th[~front]-t2)/(tm-t2)*(t1-tm)
        sig[~front]=k*(r*np.clip(np.cos(eq)-np.cos(t1),0,None))**n
        j=r*((t1-th)-(1-s)*(np.sin(t1)-np.sin(th)))
        tau=(c+sig*np.tan(phi))*(1-np.exp(-j/K))
        Wc=r*b*np.trapezoid(sig*np.cos(th)+tau*np.sin(th),th)
        DP=r*b*np.trapezoid(tau*np.cos(th)-sig*np.sin(th),th)
        T=r*r*b*np.trapezoid(tau,th)
        return Wc,DP,T
    lo,hi=1e-4,np.radians(89)
    for _ in range(80):
        mid=0.5*(lo+hi)
        if forces(mid)[0]<W: lo=mid
        else: hi=mid
    t1=0.5*(lo+hi); Wc,DP,T=forces(t1)
    return r*(1-np.cos(t1)),DP,T,np.degrees(t1)
if __name__=='__main__':
    soils={
     'LETE sand (Wong)':dict(n=0.79,kc=102e3,kphi=5301e3,c=1.3e3,phi_deg=31.1,K=0.012,c1=0.43,c2=0.32),
     'LLL dry sand (Bekker/Wong), K=2.5cm':dict(n=1.1,kc=0.99e3,kphi=1528.43e3,c=1.04e3,phi_deg=28,K=0.025,c1=0.18,c2=0.32),
     'Ishigami lunar simulant':dict(n=1.0,kc=1.37e3,kphi=8.14e5,c=0.8e3,phi_deg=37.2,K=0.036,c1=0.40,c2=0.15),
     'MarsTTA MARS_DRIFT_SAND':dict(n=1.1,kc=0.99e3,kphi=1528.43e3,c=1.6e3,phi_deg=18,K=0.025,c1=0.18,c2=0.32),
    }
    if __name__=="__main__":
      pass
    W=183*3.721/6; r=0.13; b=0.16
    print('W per wheel',W)
    for name,p in soils.items():
        print(name)
        for s in [0.0,0.05,0.1,0.2,0.3,0.4,0.6,0.8]:
            z,DP,T,t1=perf(s,W,r,b,**p)
            print(f"  s={s:4.2f} z={z*1000:6.1f}mm th1={t1:5.1f} DP/W={DP/W:+.3f} T={T:5.2f}Nm")
