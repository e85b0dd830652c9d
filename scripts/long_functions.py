#!/usr/bin/env python3
"""Lists functions longer than a limit (default 80 lines) in the workspace's Rust files.

Usage: scripts/long_functions.py [ROOT] [LIMIT]. A rough brace-matching scan (strings and
comments stripped per line), good enough to find candidates; `test` marks test code.
"""
import os,re,sys,glob
root=sys.argv[1] if len(sys.argv)>1 else '.'; limit=int(sys.argv[2]) if len(sys.argv)>2 else 80
fnre=re.compile(r'^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?(?:unsafe\s+)?(?:extern\s+"C"\s+)?fn\s+([A-Za-z0-9_]+)')
res=[]
for f in glob.glob(root+'/**/*.rs',recursive=True):
    if '/target/' in f: continue
    lines=open(f,errors='replace').read().split('\n')
    i=0
    while i<len(lines):
        m=fnre.match(lines[i])
        if m and not lines[i].rstrip().endswith(';'):
            # find opening brace
            depth=0; started=False; j=i
            while j<len(lines):
                code=re.sub(r'//.*','',lines[j])
                code=re.sub(r'"(\\.|[^"\\])*"','""',code)
                code=re.sub(r"'(\\.|[^'\\])'","''",code)
                for ch in code:
                    if ch=='{': depth+=1; started=True
                    elif ch=='}': depth-=1
                if started and depth==0: break
                if not started and code.strip().endswith(';'): break
                j+=1
            n=j-i+1
            if started and n>limit:
                res.append((n,os.path.relpath(f,root),i+1,m.group(1),'test' if '/tests/' in f or '#[test]' in lines[i-1] else ''))
            i+=1
        else: i+=1
for r in sorted(res,reverse=True): print(*r)
