#!/usr/bin/env python3
"""Finds cycles between the top-level modules of each workspace crate.

Usage: scripts/module_cycles.py [ROOT]. Edges are `crate::module` paths (and names the crate
root re-exports) outside `#[cfg(test)] mod tests`; prints each strongly connected component
of more than one module and exits 1 if there is any.
"""
import os,re,sys,glob
root=sys.argv[1] if len(sys.argv)>1 else '.'
found=False
for cargo in sorted(glob.glob(root+'/*/Cargo.toml')):
    crate=os.path.dirname(cargo); src=crate+'/src'
    if not os.path.isdir(src): continue
    mods={}
    reexp={}
    for lib in ('lib.rs','main.rs'):
        if os.path.exists(src+'/'+lib):
            t=open(src+'/'+lib).read()
            for m,items in re.findall(r'pub(?:\(crate\))? use ([a-z_0-9]+)::\{?([^;]*?)\}?;',t,re.S):
                for it in re.split(r'[,\s]+',items):
                    it=it.split(' as ')[-1].strip()
                    if it: reexp[it]=m
    for f in glob.glob(src+'/**/*.rs',recursive=True):
        rel=os.path.relpath(f,src)[:-3]
        top=rel.split('/')[0]
        if top in('lib','main') or rel.startswith('bin/'): continue
        text=open(f).read()
        # strip test modules roughly
        text=re.split(r'#\[cfg\(test\)\]\s*mod tests',text)[0]
        text=re.sub(r'//[^\n]*','',text)
        refs=set(re.findall(r'crate::([a-z_][a-z0-9_]*)',text))
        refs|={reexp[n] for n in re.findall(r'crate::([A-Z][A-Za-z0-9_]*)',text) if n in reexp}
        for grp in re.findall(r'crate::\{([^}]*)\}',text):
            for n in re.split(r'[,\s]+',grp):
                n=n.split('::')[0]
                if n in reexp: refs.add(reexp[n])
                elif n[:1].islower(): refs.add(n)
        if rel.count('/')==1 or rel.endswith('/mod'):
            refs|=set() 
        mods.setdefault(top,set()).update(r for r in refs if r!=top)
    # cycles via DFS
    names=set(mods)
    g={m:{r for r in rs if r in names} for m,rs in mods.items()}
    idx={};low={};st=[];on=set();out=[];c=[0]
    def sc(v):
        idx[v]=low[v]=c[0];c[0]+=1;st.append(v);on.add(v)
        for w in g[v]:
            if w not in idx: sc(w);low[v]=min(low[v],low[w])
            elif w in on: low[v]=min(low[v],idx[w])
        if low[v]==idx[v]:
            comp=[]
            while True:
                w=st.pop();on.discard(w);comp.append(w)
                if w==v:break
            if len(comp)>1: out.append(comp)
    for v in g:
        if v not in idx: sc(v)
    for comp in out:
        found=True
        print(os.path.basename(crate),'cycle:',sorted(comp), {m:sorted(g[m]&set(comp)) for m in comp})
sys.exit(1 if found else 0)
