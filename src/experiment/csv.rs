//! The per-tick CSV log: its header and lines.

use super::*;

/// The CSV log's header line (with its newline).
pub fn csv_header(joint_names: &[String]) -> String {
    let mut s = String::from(
        "t,px_d,py_d,pz_d,px,py,pz,qw_d,qx_d,qy_d,qz_d,qw,qx,qy,qz,ex,ey,ez,erx,ery,erz,evx,evy,evz,ewx,ewy,ewz,e_pos,e_orient",
    );
    for j in joint_names {
        s.push_str(&format!(",tau_{j}"));
    }
    s.push_str(",clipped,sigma_min,tick_ns,pose_norm_err,at_bound,scale,torque_ratio\n");
    s
}

/// One tick of the CSV log (with its newline).
pub fn write_csv_line(w: &mut impl std::io::Write, r: &Row) -> std::io::Result<()> {
    write!(w, "{:.3}", r.t)?;
    for v in r
        .p_d
        .iter()
        .chain(&r.p_c)
        .chain(&r.quat_d)
        .chain(&r.quat_c)
        .chain(&r.pos_err)
        .chain(&r.orient_err)
        .chain(&r.lin_vel_err)
        .chain(&r.ang_vel_err)
        .chain([&r.e_pos, &r.e_orient])
        .chain(&r.tau)
    {
        write!(w, ",{v:e}")?;
    }
    writeln!(
        w,
        ",{},{:e},{},{:e},{},{:e},{:e}",
        r.clipped,
        r.sigma_min,
        r.tick_ns,
        r.pose_norm_err,
        u8::from(r.at_bound),
        r.scale,
        r.torque_ratio
    )
}
