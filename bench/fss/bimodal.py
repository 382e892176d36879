"""Is M_max/M_tot at one load bimodal? Likelihood ratio of a two-component against a
one-component normal mixture over realizations, with a parametric bootstrap under the
one-component fit (pure Python)."""
import csv, math, random, sys

def loglik1(x):
    n=len(x); m=sum(x)/n; v=sum((a-m)**2 for a in x)/n
    return sum(-0.5*math.log(2*math.pi*v)-(a-m)**2/(2*v) for a in x), (m, v)

def loglik2(x, iters=300):
    best=-1e300; bp=None
    xs=sorted(x); n=len(x)
    for split in (0.3,0.5,0.7):
        k=int(split*n); a=xs[:k]; b=xs[k:]
        p=k/n; m1=sum(a)/len(a); m2=sum(b)/len(b)
        v1=max(sum((t-m1)**2 for t in a)/len(a),1e-4); v2=max(sum((t-m2)**2 for t in b)/len(b),1e-4)
        for _ in range(iters):
            r=[]
            for t in x:
                f1=p*math.exp(-(t-m1)**2/(2*v1))/math.sqrt(2*math.pi*v1)
                f2=(1-p)*math.exp(-(t-m2)**2/(2*v2))/math.sqrt(2*math.pi*v2)
                r.append(f1/(f1+f2+1e-300))
            s=sum(r); p=min(max(s/n,1e-3),1-1e-3)
            m1=sum(ri*t for ri,t in zip(r,x))/max(s,1e-12); m2=sum((1-ri)*t for ri,t in zip(r,x))/max(n-s,1e-12)
            v1=max(sum(ri*(t-m1)**2 for ri,t in zip(r,x))/max(s,1e-12),1e-4)
            v2=max(sum((1-ri)*(t-m2)**2 for ri,t in zip(r,x))/max(n-s,1e-12),1e-4)
        ll=sum(math.log(p*math.exp(-(t-m1)**2/(2*v1))/math.sqrt(2*math.pi*v1)+(1-p)*math.exp(-(t-m2)**2/(2*v2))/math.sqrt(2*math.pi*v2)) for t in x)
        if ll>best: best=ll; bp=(p,m1,v1,m2,v2)
    return best, bp

def values(files, load):
    out=[]
    for f in files:
        for r in csv.DictReader(open(f)):
            if abs(float(r['load'])-load)<1e-9: out.append(float(r['m_max_over_m_tot']))
    return out

if __name__=='__main__':
    load=float(sys.argv[1]); files=sys.argv[2:]
    x=values(files, load)
    l1,(m,v)=loglik1(x); l2,p2=loglik2(x)
    lr=2*(l2-l1)
    rng=random.Random(1)
    B=200; exceed=0
    for _ in range(B):
        y=[rng.gauss(m, math.sqrt(v)) for _ in x]
        a,_=loglik1(y); b,_=loglik2(y, iters=100)
        if 2*(b-a)>=lr: exceed+=1
    print(f"load {load}: {len(x)} realizations, mean {m:.3f}, sd {math.sqrt(v):.3f}")
    print(f"two components: weight {p2[0]:.2f} at {p2[1]:.3f} (sd {math.sqrt(p2[2]):.3f}), {1-p2[0]:.2f} at {p2[3]:.3f} (sd {math.sqrt(p2[4]):.3f})")
    print(f"LR = {lr:.2f}; parametric bootstrap under one normal: p = {(exceed+1)/(B+1):.4f} ({exceed}/{B})")
