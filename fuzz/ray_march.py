#!/usr/bin/env python3
"""psi-render's images against a ray marcher that shares none of its code
(session 29): each sample's cell is found by brute force among all cells
(barycentric coordinates), the scalar interpolated there, the transfer
function applied in f64 and emission-absorption integrated exactly per
step (3,000 steps across the bounding box). Prints the largest
difference, in 8-bit steps, over random pixels of each view.

    pip install numpy pillow
    cargo build --release -p psi-render --bin psi-render --example mesh_json
    python3 fuzz/ray_march.py [PIXELS]

The views: the blob, torus and Marschner-Lobb meshes psi-render generates
(resolution 8) and the VTK-written Delaunay cube of
crates/psi-render/tests/data, from outside, from inside and from the
side. The cost is cells x steps per pixel, so keep the meshes small.
"""
import json, sys, math, subprocess, random, os
import numpy as np
from PIL import Image
ROOT=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
R=os.path.join(ROOT, "target/release/psi-render")
DUMP=os.path.join(ROOT, "target/release/examples/mesh_json")
def mesh(path):
    j=json.loads(subprocess.run([DUMP,path],capture_output=True,text=True).stdout.split("\n")[0])
    P=np.array(j["points"]).reshape(-1,3); T=np.array(j["cells"] if "cells" in j else j["tets"]).reshape(-1,4); S=np.array(j["scalars"])
    return P,T,S
def run(path, tfpath, pos, foc, up, angle, W, H, npix=30, seed=1):
    """Render one view with psi-render and march npix of its pixels."""
    P,T,S=mesh(path); A=P[T[:,0]]; M=np.stack([P[T[:,1]]-A,P[T[:,2]]-A,P[T[:,3]]-A],axis=2); Minv=np.linalg.inv(M)
    lo=P.min(0); hi=P.max(0)
    tf=json.load(open(tfpath))["points"]; xs=np.array([p["scalar"] for p in tf]); vals=np.array([[p["attenuation"]]+p["color"] for p in tf])
    out=os.path.join(TMP, "view.png")
    subprocess.run([R,"render",path,"--scalar","density","--tf",tfpath,"--size",f"{W}x{H}","--camera-position",",".join(map(str,pos)),"--focal-point",",".join(map(str,foc)),"--view-up",",".join(map(str,up)),"--view-angle",str(angle),"-o",out],check=True,capture_output=True)
    img=Image.open(out).load()
    pos=np.array(pos,float); f=np.array(foc,float)-pos; f/=np.linalg.norm(f); r=np.cross(f,up); r/=np.linalg.norm(r); u=np.cross(r,f); th=math.tan(math.radians(angle)/2)
    rng=random.Random(seed); worst=0; brightest=0
    for _ in range(npix):
        i,jj=rng.randrange(W),rng.randrange(H)
        x=(2*(i+0.5)/W-1)*th*W/H; y=(1-2*(jj+0.5)/H)*th; d=f+x*r+y*u; d/=np.linalg.norm(d)
        # ray span inside the bounding box
        with np.errstate(divide='ignore',invalid='ignore'):
            t1=(lo-pos)/d; t2=(hi-pos)/d
        tn=np.nanmax(np.minimum(t1,t2)); tx=np.nanmin(np.maximum(t1,t2)); tn=max(tn,0)
        if not tx>tn: c=np.zeros(3)
        else:
            n=3000; t=np.linspace(tn,tx,n+1); tm=(t[:-1]+t[1:])/2; h=(tx-tn)/n; X=pos[None]+tm[:,None]*d[None]
            s=np.full(n,np.nan)
            for k0 in range(0,n,100):
                Xs=X[k0:k0+100]; b=np.einsum('cij,ncj->nci',Minv,Xs[:,None,:]-A[None]); l0=1-b.sum(-1); ins=(b>=-1e-12).all(-1)&(l0>=-1e-12)
                has=ins.any(1); c0=ins.argmax(1)
                for n_ in np.nonzero(has)[0]:
                    cc=c0[n_]; bb=b[n_,cc]; s[k0+n_]=S[T[cc,0]]*(1-bb.sum())+S[T[cc,1]]*bb[0]+S[T[cc,2]]*bb[1]+S[T[cc,3]]*bb[2]
            v=np.stack([np.interp(np.nan_to_num(s,nan=xs[0]),xs,vals[:,q]) for q in range(4)],-1); v[np.isnan(s)]=0
            a=np.exp(-v[:,0]*h); Tr=np.concatenate([[1],np.cumprod(a)[:-1]]); c=((Tr*(1-a))[:,None]*v[:,1:]).sum(0)
        want=[min(255,max(0,round(255*q))) for q in c]; got=img[i,jj]
        dd=max(abs(want[q]-got[q]) for q in range(3)); worst=max(worst,dd); brightest=max(brightest,max(want))
        if dd>2: print("  pixel",i,jj,"march",want,"psi",got)
    print(f"{os.path.basename(path)} from {[round(float(q), 3) for q in pos]}: largest difference {worst}/255 over {npix} pixels (brightest {brightest}/255)", flush=True)
if __name__=="__main__":
    import tempfile
    npix=int(sys.argv[1]) if len(sys.argv)>1 else 30
    TMP=tempfile.mkdtemp()
    tf=os.path.join(TMP, "tf.json")
    json.dump({"points":[{"scalar":0.0,"color":[0,0,0],"attenuation":0.0},
                         {"scalar":0.5,"color":[1,0.5,0.2],"attenuation":2.0},
                         {"scalar":1.0,"color":[1,1,1],"attenuation":6.0}]}, open(tf,"w"))
    meshes=[]
    for name in ["blob","torus","marschner-lobb"]:
        m=os.path.join(TMP, name+".vtu")
        subprocess.run([R,"generate",name,"--resolution","8","-o",m],check=True,capture_output=True)
        meshes.append((m,[0.0,0.0,0.0]))
    meshes.append((os.path.join(ROOT,"crates/psi-render/tests/data/vtk-ascii.vtu"),[0.5,0.5,0.5]))
    for m,c in meshes:
        for pos,foc,ang in [([2.2,1.9,2.6],[0,0,0],30),([0.1,-0.05,0.2],[3,2,1],80),([-3,0.5,0.2],[0,0,0],40)]:
            run(m,tf,[p+q for p,q in zip(pos,c)],[p+q for p,q in zip(foc,c)],[0,0,1],ang,48,40,npix)
