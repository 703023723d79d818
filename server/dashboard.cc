#include "server/dashboard.h"

namespace prism::server {

const std::string& DashboardHtml() {
  static const std::string page = R"html(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>prism dashboard</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}
h1{font-size:1.4em}h2{font-size:1.15em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}
.st-succeeded{color:#187a2f}.st-failed,.st-cancelled{color:#b00}.st-running{color:#a66b00}
.plots{display:flex;flex-wrap:wrap;gap:1em}svg{border:1px solid #ddd;background:#fff}
.muted{color:#777}
</style></head><body>
<h1>prism evaluation dashboard</h1>
<p class="muted">Baseline for paired tests: <select id="baseline"></select>
 &middot; JSON: <a href="/v1/dashboard">/v1/dashboard</a> &middot; <a href="/metrics">/metrics</a>
 &middot; refreshed <span id="when">never</span></p>
<table id="sweeps"><thead><tr><th>id</th><th class="l">name</th><th class="l">status</th><th>progress</th>
<th>jobs</th><th>queued</th><th>running</th><th>done</th><th>retrying</th><th>dead</th><th>ETA s</th></tr></thead><tbody></tbody></table>
<div id="details"></div>
<script>
"use strict";
const METHODS=["bc","dp","mppi","mppi_warm","prism_mppi","prism_cem","cem","oracle_mppi","oracle_cem"];
const COLORS=["#1f77b4","#ff7f0e","#2ca02c","#d62728","#9467bd","#8c564b","#e377c2"];
const sel=document.getElementById("baseline");
for(const m of METHODS){const o=document.createElement("option");o.value=m;o.textContent=m;if(m==="mppi")o.selected=true;sel.appendChild(o);}
sel.onchange=refresh;
function el(tag,attrs,text){const e=document.createElement(tag);for(const k in attrs||{})e.setAttribute(k,attrs[k]);if(text!==undefined)e.textContent=text;return e;}
function svgEl(tag,attrs){const e=document.createElementNS("http://www.w3.org/2000/svg",tag);for(const k in attrs)e.setAttribute(k,attrs[k]);return e;}
function fmt(x,d){return x===null||x===undefined?"–":Number(x).toFixed(d);}
function pct(x){return x===null||x===undefined?"–":(100*x).toFixed(1)+"%";}
// Lines of success rate (mean, with +-std bars) against a numeric x per series.
function plot(title,series,xlabel,logx){
  const W=380,H=240,L=45,R=110,T=25,B=35;
  const svg=svgEl("svg",{width:W,height:H,viewBox:`0 0 ${W} ${H}`});
  const t=svgEl("text",{x:L,y:15,"font-size":12});t.textContent=title;svg.appendChild(t);
  const xs=[].concat(...series.map(s=>s.points.map(p=>p.x)));
  if(!xs.length)return svg;
  const fx=v=>logx?Math.log2(v):v;
  let x0=Math.min(...xs.map(fx)),x1=Math.max(...xs.map(fx));if(x0===x1){x0-=1;x1+=1;}
  const px=v=>L+(fx(v)-x0)/(x1-x0)*(W-L-R),py=v=>T+(1-v)*(H-T-B);
  svg.appendChild(svgEl("line",{x1:L,y1:py(0),x2:W-R,y2:py(0),stroke:"#999"}));
  svg.appendChild(svgEl("line",{x1:L,y1:py(0),x2:L,y2:py(1),stroke:"#999"}));
  for(const v of [0,0.5,1]){const tt=svgEl("text",{x:L-5,y:py(v)+4,"font-size":10,"text-anchor":"end"});tt.textContent=v;svg.appendChild(tt);}
  for(const v of [...new Set(xs)]){const tt=svgEl("text",{x:px(v),y:H-B+14,"font-size":10,"text-anchor":"middle"});tt.textContent=v;svg.appendChild(tt);}
  const xl=svgEl("text",{x:(L+W-R)/2,y:H-5,"font-size":11,"text-anchor":"middle"});xl.textContent=xlabel;svg.appendChild(xl);
  series.forEach((s,i)=>{
    const c=COLORS[METHODS.indexOf(s.name)%COLORS.length]||COLORS[i%COLORS.length];
    const pts=s.points.slice().sort((a,b)=>a.x-b.x);
    svg.appendChild(svgEl("polyline",{points:pts.map(p=>px(p.x)+","+py(p.y)).join(" "),fill:"none",stroke:c,"stroke-width":2}));
    for(const p of pts){
      svg.appendChild(svgEl("line",{x1:px(p.x),x2:px(p.x),y1:py(Math.min(1,p.y+p.e)),y2:py(Math.max(0,p.y-p.e)),stroke:c}));
      svg.appendChild(svgEl("circle",{cx:px(p.x),cy:py(p.y),r:3,fill:c}));
    }
    const lg=svgEl("text",{x:W-R+8,y:T+12+14*i,"font-size":11,fill:c});lg.textContent=s.name;svg.appendChild(lg);
  });
  return svg;
}
function group(cells,keyf){const m=new Map();for(const c of cells){const k=keyf(c);if(!m.has(k))m.set(k,[]);m.get(k).push(c);}return m;}
function renderSweep(s){
  const box=el("div");box.appendChild(el("h2",{},`#${s.id} ${s.name} — ${s.status}`));
  const tbl=el("table");const hr=el("tr");
  for(const h of ["task","method","K","s","seeds","episodes","success mean","std","median ms/plan","Δ vs baseline","p (paired t)","p (McNemar)","weights (sha256)"])hr.appendChild(el("th",{},h));
  tbl.appendChild(hr);
  for(const c of s.results){
    const tr=el("tr");const cmp=c.comparison;
    const vals=[c.task,c.method,c.K??"–",c.s??"–",c.seeds,c.episodes,pct(c.mean),pct(c.std),fmt(c.median_ms_per_plan,1),
      cmp?pct(cmp.paired_t.mean_diff):"–",cmp?fmt(cmp.paired_t.p_value,4):"–",cmp?fmt(cmp.mcnemar.p_value,4):"–",
      (c.models_sha256||[]).map(d=>d.slice(0,12)).join(" ")||"–"];
    vals.forEach((v,i)=>tr.appendChild(el("td",i<2?{class:"l"}:{},String(v))));
    if(c.mixed_weights){tr.lastChild.textContent+=" ⚠ mixed";tr.lastChild.title="this cell's episodes ran on different weight files";tr.style.background="#fdd";}
    tbl.appendChild(tr);
  }
  box.appendChild(tbl);
  const plots=el("div",{class:"plots"});
  for(const [task,cells] of group(s.results,c=>c.task)){
    const withK=cells.filter(c=>c.K!==null);
    const byK=[...group(withK,c=>c.method)].map(([m,cs])=>{
      // one point per K: the cell with s = 1 (or the first s) of that K
      const pts=[...group(cs,c=>c.K)].map(([k,v])=>{const c=v.find(x=>x.s===null||x.s===1)||v[0];return {x:k,y:c.mean,e:c.std};});
      return {name:m,points:pts};});
    if(byK.length)plots.appendChild(plot(`${task}: success vs K`,byK,"K (log2)",true));
    const withS=cells.filter(c=>c.s!==null);
    const byS=[...group(withS,c=>c.method+(c.K!==null?" K="+c.K:""))].map(([m,cs])=>({name:m,points:cs.map(c=>({x:c.s,y:c.mean,e:c.std}))}));
    if(byS.some(x=>x.points.length>1))plots.appendChild(plot(`${task}: success vs s`,byS,"prior scale s",false));
  }
  box.appendChild(plots);
  return box;
}
async function refresh(){
  try{
    const r=await fetch("/v1/dashboard?baseline="+encodeURIComponent(sel.value));
    const d=await r.json();
    const tb=document.querySelector("#sweeps tbody");tb.textContent="";
    const det=document.getElementById("details");det.textContent="";
    for(const s of d.sweeps){
      const n=s.jobs_by_state,tr=el("tr");
      const vals=[s.id,s.name,s.status,pct(s.progress),s.jobs,n.queued,n.running,n.succeeded,n.failed,n.dead,fmt(s.eta_seconds,0)];
      vals.forEach((v,i)=>{const td=el("td",i===1||i===2?{class:"l"}:{},String(v));if(i===2)td.className="l st-"+s.status;tr.appendChild(td);});
      tb.appendChild(tr);
      det.appendChild(renderSweep(s));
    }
    document.getElementById("when").textContent=new Date().toLocaleTimeString();
  }catch(e){document.getElementById("when").textContent="error: "+e;}
}
refresh();setInterval(refresh,5000);
</script></body></html>
)html";
  return page;
}

}  // namespace prism::server
