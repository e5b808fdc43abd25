//! The authors' INTO-CPS naming: their Maestro CSV columns
//! (`{LeadCar}.LeadCar.speed`, `{SimpleCar2}.SimpleCar2.x`,
//! `{Controller1}.Controller1.accdes`, `{Attack}.Attack.output`) as our trace
//! columns (`leader.v`, `car2.x`, `cacc1.accdes`, `attack1.output`), for
//! comparing traces with theirs.

/// Our trace column for one of the authors' Maestro columns, if it has one.
pub fn our_column(maestro: &str) -> Option<String> {
    let (_, inst_port) = maestro.split_once("}.")?;
    let (inst, port) = inst_port.split_once('.')?;
    let unit = if inst == "LeadCar" {
        "leader".to_string()
    } else if let Some(n) = inst.strip_prefix("SimpleCar") {
        format!("car{n}")
    } else if let Some(n) = inst.strip_prefix("Controller") {
        format!("cacc{n}")
    } else if inst == "Attack" {
        "attack1".to_string()
    } else {
        return None;
    };
    let port = match port {
        "x" => "x",
        "speed" => "v",
        "accel" => "a",
        "accdes" => "accdes",
        "output" => "output",
        _ => return None,
    };
    Some(format!("{unit}.{port}"))
}

#[cfg(test)]
mod tests {
    use super::our_column;

    #[test]
    fn maestro_names() {
        assert_eq!(
            our_column("{LeadCar}.LeadCar.speed").as_deref(),
            Some("leader.v")
        );
        assert_eq!(
            our_column("{SimpleCar3}.SimpleCar3.x").as_deref(),
            Some("car3.x")
        );
        assert_eq!(
            our_column("{Controller2}.Controller2.accdes").as_deref(),
            Some("cacc2.accdes")
        );
        assert_eq!(
            our_column("{Attack}.Attack.output").as_deref(),
            Some("attack1.output")
        );
        assert_eq!(our_column("step-size"), None);
        assert_eq!(our_column("{LeadCar}.LeadCar.x_noise"), None);
    }
}
