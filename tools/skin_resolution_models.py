#!/usr/bin/env python3
"""Writes the physics-skin study's model files (tools/skin_resolution.sh): the TPD fetus with a
physics skin of faces about H mm across on every segment and the fluid's drag over faces about
HF mm across (default 4, models/fetus/body.toml's), the counts from each shape's equator and
meridian lengths in models/fetus/body.toml. (The default body's own counts were written by
`skin_resolution_models.py 1.5 default`.)

usage: skin_resolution_models.py H NAME [HF]   -> models/fetus/skin_resolution/NAME.toml
"""
import math
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
skins = {}
txt = open(os.path.join(ROOT, "models/fetus/body.toml")).read()
for blk in txt.split('[[skin]]')[1:]:
    g=lambda k: re.search(rf'^{k}\s*=\s*(.+?)\s*(#.*)?$', blk, re.M)
    seg=g('segment').group(1).strip('"'); shape=g('shape').group(1).strip('"')
    d={'shape':shape}
    if shape=='capsule': d['r']=float(g('radius').group(1)); d['L']=float(g('length').group(1))
    else:
        d['abc']=[float(x) for x in g('semi_axes').group(1).strip('[]').split(',')]
        d['e1']=float(g('e1').group(1)) if g('e1') else 1.0; d['e2']=float(g('e2').group(1)) if g('e2') else 1.0
    skins[seg]=d
def sp(t,e): return math.copysign(abs(t)**e,t)
def curve_len(f,n=4000):
    pts=[f(i/n) for i in range(n+1)]
    return sum(math.dist(pts[i],pts[i+1]) for i in range(n))
def counts(d,h):
    if d['shape']=='capsule':
        r,L=d['r'],d['L']
        return dict(around=max(8,math.ceil(2*math.pi*r/h)), along=max(1,math.ceil(L/h)), cap_rings=max(2,math.ceil(0.5*math.pi*r/h)))
    a,b,c=d['abc']; e1,e2=d['e1'],d['e2']
    eq=curve_len(lambda s:(a*sp(math.cos(2*math.pi*s),e2), b*sp(math.sin(2*math.pi*s),e2)))
    mer=max(curve_len(lambda s:(q*sp(math.cos(-math.pi/2+math.pi*s),e1), c*sp(math.sin(-math.pi/2+math.pi*s),e1))) for q in (a,b))
    return dict(around=max(8,math.ceil(eq/h)), along=max(4,math.ceil(mer/h)))
h=float(sys.argv[1])*1e-3; name=sys.argv[2]; hf=float(sys.argv[3] if len(sys.argv)>3 else 4)*1e-3
fl = f' and the fluid\'s drag over faces about {hf * 1e3:g} mm across'
out=[f'# The TPD fetus with a physics skin of faces about {sys.argv[1]} mm across on every segment{fl}',
     '# (counts from each shape\'s equator and meridian lengths; tools/skin_resolution_models.py):',
     '# one of the physics-skin convergence study\'s resolutions (tools/skin_resolution.sh,',
     '# docs/fetal_body.md).','extends = "../tpd.toml"','','[model]',f'name = "fetus_tpd_{name}"','']
tot=0
for seg,d in skins.items():
    k=counts(d,h)
    if d['shape']=='capsule': tot+=2*k['around']*(k['along']+2*k['cap_rings']-1)+ 0
    else: tot+=2*k['around']*(k['along']-1)
    out+=['[[skin]]',f'segment = "{seg}"','physics = { '+', '.join(f'{x} = {y}' for x,y in k.items())+' }']
    if hf: out+=['fluid = { '+', '.join(f'{x} = {y}' for x,y in counts(d,hf).items())+' }']
    out+=['']
open(os.path.join(ROOT, f'models/fetus/skin_resolution/{name}.toml'),'w').write('\n'.join(out).rstrip()+'\n')
print(name, 'about', tot, 'faces')
