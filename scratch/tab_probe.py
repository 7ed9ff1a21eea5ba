import sys, time, numpy as np, torch
from omegaconf import OmegaConf
from discor_platform.config.schema import FQIConfig, WEIGHTING_SCHEMAS
from discor_platform.tabular import build_mdp
from discor_platform.agents.fqi import FQI
from discor_platform.sources.exact import ExactTable
from discor_platform.weighting.exact import make_exact_weighting
torch.set_num_threads(1)
name=sys.argv[1]; latch=sys.argv[2]=="1"; K=int(sys.argv[3])
mdp=build_mdp(name)
torch.manual_seed(0)
cfg=OmegaConf.structured(FQIConfig); cfg.network="tabular"; cfg.legacy_rtol_latch=latch
ag=FQI(cfg,None,torch.device("cpu"),mdp)
w=make_exact_weighting(OmegaConf.structured(WEIGHTING_SCHEMAS["uniform"]),ag,mdp,"cpu")
tab=ExactTable(mdp); idx=np.arange(len(tab)); b=tab.get(idx,"cpu")
qs=mdp.q_star(0.95,0.01); t=time.time(); steps=0
for k in range(1,K+1):
    info=ag.update(b,w.weights(idx,b,ag)); steps+=info["fit_steps"].item()
    if k%25==0: print(k, np.abs(ag.q_table()-qs).max(), np.abs(ag.q_table()-qs).mean(), steps, time.time()-t, flush=True)
